"""Bit-exact warp model: division arithmetic, coordinate error, fills, against OpenCV."""

from __future__ import annotations

import cv2
import numpy as np
import pytest
from numba import njit

from tarmac.errors import TarmacError
from tarmac.geometry import homography as g
from tarmac.models import warp as wm
from tarmac.models.remap import FILL_WORD, reach, remap_model

KINDS = ("rotation", "perspective", "birdseye")


@njit(cache=True)
def _reciprocal_in_float(dm):
    # step 4 as warp_model's fused kernel computes it (float64, the seed by one division)
    out = np.empty(dm.shape[0], np.int64)
    for k in range(dm.shape[0]):
        dq = dm[k] / 8192.0
        out[k] = np.int64(wm._newton(dq, wm._seed_of(dq)) * 134217728.0)
    return out


def test_reciprocal_exhaustive():
    """Every 24-bit normalised denominator: the Newton step's delta fits its s18 register, R
    fits u25 and is within 2^-21 of 2^47 / Dm (datasheet "Projective division"); the fused
    kernel's float64 form (seed by division instead of the table) gives the same R."""
    dm = np.arange(1 << 23, 1 << 24, dtype=np.int64)
    r0 = wm.SEED[(dm >> 13) & 1023]
    delta = ((1 << 37) - dm * r0) >> 10
    assert np.abs(delta).max() < 1 << 17  # fits the s18 register (measured max 69056)
    r = (r0 << 10) + ((r0 * delta) >> 17)
    assert r.max() < 1 << 25
    rel = np.abs(r / (2.0 ** 47 / dm) - 1)
    assert rel.max() < 2.0 ** -21
    np.testing.assert_array_equal(_reciprocal_in_float(dm.astype(np.float64)), r)


def test_seed_table_matches_formula():
    i = np.arange(1024)
    np.testing.assert_array_equal(wm.SEED, np.round(2.0 ** 25 / (2049 + 2 * i)).astype(np.int64))
    assert wm.SEED.min() >= 1 << 13 and wm.SEED.max() < 1 << 14


@pytest.mark.parametrize("kind", KINDS)
def test_coordinate_error_over_frame(kind):
    """The division's result (1/1024 px) against float64 over whole 1024×768 frames."""
    rng = np.random.default_rng(7)
    size = (1024, 768)
    worst = 0.0
    for _ in range(4):
        H = g.random_homography(kind, size, rng)
        xs, ys, ok = wm.source_points(wm.quantize(H, size))
        ex, ey, D = wm.exact_points(H, size)
        m = ok & (ex > -2) & (ex < size[0] + 1) & (ey > -2) & (ey < size[1] + 1)
        assert m.mean() > 0.15
        worst = max(worst, np.abs(xs - ex)[m].max(), np.abs(ys - ey)[m].max())
        # fills for D <= 0 and overflow only where the true point is behind or >= 2^12 px away
        far = ~ok & (D > 0)
        assert not np.any(far & (np.abs(ex) < 4000) & (np.abs(ey) < 4000))
    assert worst < 0.004, worst


def test_running_sums_equal_products():
    """The generator's running sums (warp_words) and direct products (source_points) agree."""
    rng = np.random.default_rng(2)
    size = (301, 177)
    for kind in KINDS:
        co = wm.quantize(g.random_homography(kind, size, rng), size)
        words = wm.warp_words(co)
        xs, ys, ok = wm.source_points(co)
        wx = (np.round(xs * 1024).astype(np.int64) + 8) >> 4
        wy = (np.round(ys * 1024).astype(np.int64) + 8) >> 4
        inside = ok & (wx >= 0) & (wx <= 64 * 300) & (wy >= 0) & (wy <= 64 * 176)
        dy = np.clip((wy >> 6) - np.arange(size[1])[:, None], -256, 255)
        want = np.where(inside, ((wx >> 6) << 21) | ((dy & 511) << 12) | ((wx & 63) << 6) | (wy & 63), FILL_WORD)
        np.testing.assert_array_equal(words, want.astype(np.uint32))


def test_identity_and_integer_shift_are_exact():
    rng = np.random.default_rng(0)
    img = rng.integers(0, 256, (40, 64), dtype=np.uint8)
    np.testing.assert_array_equal(wm.warp_model(img, np.eye(3)), img)
    T = np.array([[1, 0, 3], [0, 1, -2], [0, 0, 1.0]])  # output(x, y) = src(x - 3, y + 2)
    out = wm.warp_model(img, T, fill=7)
    np.testing.assert_array_equal(out[:-2, 3:], img[2:, :-3])
    assert np.all(out[:, :3] == 7) and np.all(out[-2:, :] == 7)


def test_rgb_is_three_planes():
    rng = np.random.default_rng(1)
    img = rng.integers(0, 256, (48, 60, 3), dtype=np.uint8)
    H = g.random_homography("perspective", (60, 48), rng)
    out = wm.warp_model(img, H, fill=(1, 2, 3), n_lines=32)
    for ch in range(3):
        np.testing.assert_array_equal(out[..., ch], wm.warp_model(np.ascontiguousarray(img[..., ch]), H, fill=ch + 1, n_lines=32))


def test_behind_the_camera_is_filled():
    # a strong tilt puts the horizon inside the output: above it D <= 0
    size = (200, 160)
    K = np.array([[100.0, 0, 100], [0, 100, 80], [0, 0, 1]])
    a = np.radians(60)
    R = np.array([[1, 0, 0], [0, np.cos(a), -np.sin(a)], [0, np.sin(a), np.cos(a)]])
    H = K @ R @ np.linalg.inv(K)  # a camera turned by 60°: its horizon crosses the output
    img = np.full((160, 200), 200, np.uint8)
    ex, ey, D = wm.exact_points(H, size)
    assert (D <= 0).any() and (D > 0).any()
    out = wm.warp_model(img, H, fill=9, n_lines=512)
    xs, ys, ok = wm.source_points(wm.quantize(H, size))
    assert np.all(out[D <= 0] == 9) and not ok[D <= 0].any()


def test_beyond_the_cache_is_filled_and_flagged():
    rng = np.random.default_rng(4)
    img = rng.integers(1, 256, (64, 48), dtype=np.uint8)
    H = np.array([[1, 0, 0], [0, 1, -40.0], [0, 0, 1]])  # output row y reads source row y + 40
    out, flags = wm.warp_model(img, H, n_lines=16, fill=0, return_flags=True)
    up, down = reach(16)
    assert flags["reach_error"] and np.all(out[:24] == 0)
    out2, flags2 = wm.warp_model(img, H, n_lines=128, return_flags=True)
    assert not flags2["reach_error"]
    np.testing.assert_array_equal(out2[:24], img[40:])


def test_output_size_larger_and_smaller():
    rng = np.random.default_rng(5)
    img = rng.integers(0, 256, (50, 70), dtype=np.uint8)
    H = g.rotation_about((35, 25), 0.1, 1.3, (10, 5))
    for size in [(120, 90), (40, 30)]:
        out = wm.warp_model(img, H, size=size)
        assert out.shape == (size[1], size[0])
        ref = cv2.warpPerspective(img, H, size, flags=cv2.INTER_LINEAR)
        ex, ey, _ = wm.exact_points(H, size)
        m = (ex >= 1) & (ex <= 68) & (ey >= 1) & (ey <= 48)
        assert np.abs(out.astype(int) - ref)[m].max() <= 12


def test_against_opencv_on_graf(shared_data):
    """Quantisation error of the model against cv2.warpPerspective with the float H (Fig. 5.10)."""
    root = shared_data("homography_oxford_graf/graf")
    img = cv2.imread(str(root / "img1.png"), cv2.IMREAD_GRAYSCALE)
    size = (img.shape[1], img.shape[0])
    for name in ("H1to2p", "H1to3p"):
        H = np.loadtxt(root / name)
        out, flags = wm.warp_model(img, H, n_lines=512, return_flags=True)
        ref = cv2.warpPerspective(img, H, size, flags=cv2.INTER_LINEAR)
        ex, ey, _ = wm.exact_points(H, size)
        m = (ex >= 1) & (ex <= size[0] - 2) & (ey >= 1) & (ey <= size[1] - 2)
        dy = np.floor(ey) - np.arange(size[1])[:, None]
        m &= (dy >= -255) & (dy <= 254)
        d = np.abs(out.astype(int) - ref)[m]
        assert m.mean() > 0.3
        assert d.mean() < 0.2 and d.max() <= 12 and (d <= 1).mean() > 0.99, (name, d.mean(), d.max())


def test_quantize_errors():
    with pytest.raises(TarmacError, match="singular"):
        wm.quantize(np.zeros((3, 3)), (10, 10))
    with pytest.raises(TarmacError, match="3x3"):
        wm.quantize(np.eye(2), (10, 10))
    with pytest.raises(TarmacError, match="out of range"):
        wm.quantize(np.eye(3), (5000, 10))
    with pytest.raises(TarmacError, match="beyond the core's range"):
        wm.quantize(np.diag([1e-7, 1e-7, 1.0]), (100, 100))
    with pytest.raises(TarmacError, match="8-bit"):
        wm.warp_model(np.zeros((4, 4), np.uint16), np.eye(3))


@pytest.mark.parametrize("channels", [1, 3])
def test_fused_kernel_is_words_then_remap(channels):
    """warp_model (generator and remap fused per row) == remap_model(frame, warp_words(...))."""
    rng = np.random.default_rng(8)
    shape = (90, 120) if channels == 1 else (90, 120, 3)
    for kind in ("rotation", "perspective", "birdseye", "far"):
        img = rng.integers(0, 256, shape, dtype=np.uint8)
        co = wm.quantize(g.random_homography(kind, (120, 90), rng), (120, 90))
        out, flags = wm.warp_model(img, co, n_lines=32, fill=17, return_flags=True)
        ref, rflags = remap_model(img, wm.warp_words(co), n_lines=32, fill=17, return_flags=True)
        np.testing.assert_array_equal(out, ref)
        assert flags == rflags


def test_vectorised_generator_equals_integer_reference():
    """warp_words (float64 rows, vectorised) == the pixel-by-pixel integer kernel, on random
    homographies and on raw coefficients anywhere in the register ranges (D <= 0, overflow,
    every bit length of D)."""
    rng = np.random.default_rng(5)
    size = (203, 61)
    cos = [wm.quantize(g.random_homography(kind, size, rng), size) for kind in KINDS for _ in range(3)]
    for k in range(0, 34):
        # the same maps scaled down by 2^k (D's bit length from 40 down to a few bits), with
        # noise in the low bits; and raw random coefficients (mostly D <= 0 or overflow)
        base = cos[k % 9]
        n = (base.n >> k) + rng.integers(-3, 4, (2, 3))
        d = (base.d >> k) + rng.integers(-3, 4, 3)
        cos.append(wm.WarpCoefficients(n, d, size, size))
        n = rng.integers(-(1 << 35), 1 << 35, (2, 3))
        n[:, 2] = rng.integers(-(1 << 44), 1 << 44, 2)
        d = rng.integers(-(1 << 27), 1 << 27, 3)
        d[2] = rng.integers(-(1 << 20), 1 << 37)
        cos.append(wm.WarpCoefficients(n, d, size, size))
    inside = 0
    for co in cos:
        want = wm.warp_words_reference(co)
        np.testing.assert_array_equal(wm.warp_words(co), want)
        inside += int((want != FILL_WORD).sum())
    assert inside > len(cos) * size[0] * size[1] // 4


def test_fused_kernel_on_raw_coefficients():
    """warp_model == remap_model(frame, integer reference words) over coefficients anywhere in
    the register ranges, half of them with d0 = 0 (D constant along each row: the fused
    kernel's once-per-row reciprocal) and half not: D <= 0 rows, overflow, every bit length of
    D, sources beyond a small cache's reach."""
    rng = np.random.default_rng(11)
    size = (97, 43)
    img = rng.integers(0, 256, (size[1], size[0], 3), dtype=np.uint8)
    cos = []
    for k in range(34):
        base = wm.quantize(g.random_homography(KINDS[k % len(KINDS)], size, rng), size)
        n = (base.n >> k) + rng.integers(-3, 4, (2, 3))
        d = (base.d >> k) + rng.integers(-3, 4, 3)
        n2 = rng.integers(-(1 << 35), 1 << 35, (2, 3))
        n2[:, 2] = rng.integers(-(1 << 44), 1 << 44, 2)
        d2 = rng.integers(-(1 << 27), 1 << 27, 3)
        d2[2] = rng.integers(-(1 << 20), 1 << 37)
        for dd in (d, d2):
            if k % 2:
                dd[0] = 0
        cos += [wm.WarpCoefficients(n, d, size, size), wm.WarpCoefficients(n2, d2, size, size)]
    kept = 0
    for i, co in enumerate(cos):
        frame = img if i % 3 else np.ascontiguousarray(img[..., 1])
        words = wm.warp_words_reference(co)
        out, flags = wm.warp_model(frame, co, n_lines=16, fill=(5, 6, 7) if frame.ndim == 3 else 9, return_flags=True)
        ref, rflags = remap_model(frame, words, n_lines=16, fill=(5, 6, 7) if frame.ndim == 3 else 9, return_flags=True)
        np.testing.assert_array_equal(out, ref)
        assert flags == rflags
        kept += int((words != FILL_WORD).sum())
    assert kept > len(cos) * size[0] * size[1] // 4

