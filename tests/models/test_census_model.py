"""Golden model of the census stereo core: an independent NumPy reference, borders, settings."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from tarmac.models.census import (
    StereoConfig,
    census_transform,
    from_stream,
    parse_window,
    stereo_model,
    to_stream,
)


# ----------------------------------------------------------------- plain NumPy reference


def ref_census(img, ww, wh):
    h, w = img.shape
    rx, ry = ww // 2, wh // 2
    out = np.zeros((h, w), np.uint64)
    for y in range(ry, h - ry):
        for x in range(rx, w - rx):
            bits = [int(img[y + j, x + i] < img[y, x]) for j in range(-ry, ry + 1)
                    for i in range(-rx, rx + 1) if (i, j) != (0, 0)]
            out[y, x] = int("".join(map(str, bits)), 2)
    return out


def ref_stereo(left, right, cfg: StereoConfig):
    """Straightforward loops over the datasheet's steps (slow; small images only)."""
    ww, wh = cfg.window
    rx, ry = ww // 2, wh // 2
    D, nb, b = cfg.disparities, cfg.bits, cfg.agg_radius
    h, w = left.shape
    cl, cr = ref_census(left, ww, wh), ref_census(right, ww, wh)
    C = np.full((h, w, D), nb, np.int64)
    for y in range(ry, h - ry):
        for x in range(rx, w - rx):
            for d in range(D):
                if x - d >= rx:
                    C[y, x, d] = bin(int(cl[y, x]) ^ int(cr[y, x - d])).count("1")
    y0, y1, x0, x1 = ry, h - 1 - ry, rx, w - 1 - rx
    S = C.copy()
    if cfg.aggregation == "box":
        S = np.zeros_like(C)
        for y in range(y0 + b, y1 - b + 1):
            for x in range(x0 + b, x1 - b + 1):
                S[y, x] = C[y - b:y + b + 1, x - b:x + b + 1].sum(axis=(0, 1))
    elif cfg.aggregation == "sgm":
        S = np.zeros_like(C)
        dirs = [(-1, 0), (0, -1), (-1, -1), (1, -1)][:cfg.paths]
        for dx, dy in dirs:
            L = np.zeros_like(C)
            for y in range(y0, y1 + 1):
                for x in range(x0, x1 + 1):
                    px, py = x + dx, y + dy
                    if not (x0 <= px <= x1 and y0 <= py <= y1):
                        L[y, x] = C[y, x]
                        continue
                    prev = L[py, px]
                    m = prev.min()
                    for d in range(D):
                        cands = [prev[d], m + cfg.p2]
                        if d > 0:
                            cands.append(prev[d - 1] + cfg.p1)
                        if d < D - 1:
                            cands.append(prev[d + 1] + cfg.p1)
                        L[y, x, d] = C[y, x, d] + min(cands) - m
            S += L
    out = np.zeros((h, w), np.uint16)
    ax0, ax1 = x0 + b, x1 - b
    for y in range(y0 + b, y1 - b + 1):
        for x in range(ax0 + D - 1, ax1 + 1):
            s = S[y, x]
            dl = int(np.argmin(s))
            cb = int(s[dl])
            if cfg.uniqueness:
                c2 = min(int(s[d]) for d in range(D) if abs(d - dl) > 1)
                if 100 * c2 <= (100 + cfg.uniqueness) * cb:
                    continue
            if cfg.lr_max >= 0:
                xr = x - dl
                costs = [int(S[y, xr + d, d]) for d in range(D) if xr + d <= ax1]
                if abs(int(np.argmin(costs)) - dl) > cfg.lr_max:
                    continue
            val = 16 * dl
            if cfg.subpixel and 0 < dl < D - 1:
                m, p = int(s[dl - 1]), int(s[dl + 1])
                den = m + p - 2 * cb
                if den > 0:
                    q = (16 * abs(m - p) + den) // (2 * den)
                    val += q if m > p else -q
            out[y, x] = max(val, 1)
    if cfg.median:
        med = np.zeros_like(out)
        for y in range(1, h - 1):
            for x in range(1, w - 1):
                med[y, x] = np.median(out[y - 1:y + 2, x - 1:x + 2])
        out = med
    out[h - cfg.shift_y:] = 0
    out[:, w - cfg.shift_x:] = 0
    return out


def textured_pair(rng, h, w, shift, blur=0.8, noise=3):
    left = rng.integers(0, 256, (h, w), dtype=np.uint8)
    if blur:
        left = cv2.GaussianBlur(left, (3, 3), blur)
    right = np.roll(left, -shift, axis=1)
    noise = rng.integers(-noise, noise + 1, (h, w))
    return left, np.clip(right.astype(int) + noise, 0, 255).astype(np.uint8)


@pytest.mark.parametrize("window", [(5, 5), (7, 7), (9, 7)])
def test_census_codes_match_reference(window):
    img = np.random.default_rng(0).integers(0, 256, (14, 17), dtype=np.uint8)
    assert np.array_equal(census_transform(img, window), ref_census(img, *window))


SETTINGS = [
    dict(),
    dict(uniqueness=15, lr_max=1),
    dict(window=(7, 7), median=False, subpixel=False),
    dict(window=(9, 7), lr_max=0),
    dict(aggregation="box", box_radius=1, uniqueness=5),
    dict(aggregation="sgm", paths=1),
    dict(aggregation="sgm", paths=4, p1=3, p2=20, lr_max=1),
]


@pytest.mark.parametrize("kw", SETTINGS, ids=[str(k) for k in SETTINGS])
def test_model_matches_reference(kw):
    rng = np.random.default_rng(5)
    left, right = textured_pair(rng, 18, 44, 6)
    cfg = StereoConfig(**{"disparities": 16, "window": (5, 5), **kw})
    got, want = stereo_model(left, right, cfg), ref_stereo(left, right, cfg)
    bad = np.argwhere(got != want)
    assert bad.size == 0, f"{len(bad)} differ, first {tuple(bad[0])}: {got[tuple(bad[0])]} vs {want[tuple(bad[0])]}"


def test_known_shift_is_found_and_left_border_is_invalid():
    rng = np.random.default_rng(1)
    left, right = textured_pair(rng, 60, 120, 11, blur=0, noise=2)
    cfg = StereoConfig(disparities=32, window=(5, 5), median=False)
    d = stereo_model(left, right, cfg)
    assert not d[:, :cfg.left_border].any()
    inner = d[3:-3, cfg.left_border:-3]
    assert (inner > 0).mean() > 0.99
    # On white noise about 1 pixel in 12 is a local extremum (census code all 0 or all 1), and
    # matches any other extremum at zero cost: the window alone cannot tell them apart.
    d_int = stereo_model(left, right, StereoConfig(disparities=32, window=(5, 5), median=False, subpixel=False))
    assert np.mean(d_int[3:-3, cfg.left_border:-3] == 16 * 11) > 0.93
    assert np.mean(np.abs(inner / 16.0 - 11) <= 1.0) > 0.93
    # the median removes those isolated errors
    dm = stereo_model(left, right, StereoConfig(disparities=32, window=(5, 5)))[4:-4, cfg.left_border + 1:-4]
    assert np.mean(np.abs(dm / 16.0 - 11) <= 0.5) > 0.99


def test_subpixel_is_near_float_parabola():
    """The fixed-point offset is the float parabola vertex rounded to 1/16 px."""
    rng = np.random.default_rng(2)
    left, right = textured_pair(rng, 30, 80, 7)
    cfg = StereoConfig(disparities=16, median=False, subpixel=True)
    d_sub = stereo_model(left, right, cfg).astype(float) / 16
    d_int = stereo_model(left, right, StereoConfig(disparities=16, median=False, subpixel=False)) / 16
    valid = d_int > 0
    assert np.all(np.abs(d_sub[valid] - d_int[valid]) <= 0.5)


def test_stream_alignment_round_trip():
    cfg = StereoConfig(window=(9, 7), median=True)
    a = np.arange(20 * 30, dtype=np.uint16).reshape(20, 30)
    s = to_stream(a, cfg)
    assert s[cfg.shift_y, cfg.shift_x] == a[0, 0] and not s[:cfg.shift_y].any()
    back = from_stream(s, cfg)
    assert np.array_equal(back[:20 - cfg.shift_y, :30 - cfg.shift_x], a[:20 - cfg.shift_y, :30 - cfg.shift_x])


@pytest.mark.parametrize("kw,msg", [
    (dict(disparities=20), "multiple of 8"), (dict(disparities=256), "multiple of 8"),
    (dict(window=(3, 3)), "window"), (dict(aggregation="bm"), "aggregation"),
    (dict(p1=30, p2=10), "p1 <= p2"), (dict(uniqueness=101), "uniqueness"), (dict(lr_max=5), "lr_max"),
])
def test_bad_settings_are_refused(kw, msg):
    with pytest.raises(ValueError, match=msg):
        StereoConfig(**kw)


def test_pairs_of_different_size_are_refused():
    with pytest.raises(ValueError, match="one size"):
        stereo_model(np.zeros((10, 20), np.uint8), np.zeros((10, 21), np.uint8))
    with pytest.raises(ValueError, match="8-bit"):
        stereo_model(np.zeros((10, 20), np.uint16), np.zeros((10, 20), np.uint16))


def test_parse_window():
    assert parse_window("9x7") == (9, 7)
    with pytest.raises(ValueError):
        parse_window("5by5")


def test_accuracy_aims_on_cones(shared_data):
    """9x7 beats StereoBM, 5x5 + SGM (2 paths) beats StereoSGBM, on Cones (same run)."""
    from tarmac.stereo_eval import PAIRS, eval_mask, load_pair, opencv_bm, opencv_sgbm, rates

    root = shared_data("stereo_middlebury")
    L, R, gt, known = load_pair(root, PAIRS[0], 1)
    m = eval_mask(known, 64)

    def bad(d, census):
        return rates(np.maximum(d, 0), gt, m, d <= 0 if census else d < 0)[0]

    bm, sg = bad(opencv_bm(L, R, 64), False), bad(opencv_sgbm(L, R, 64), False)
    c97 = bad(stereo_model(L, R, StereoConfig(window=(9, 7))), True)
    sgm = bad(stereo_model(L, R, StereoConfig(window=(5, 5), aggregation="sgm", paths=2)), True)
    assert c97 < bm, (c97, bm)
    assert sgm < sg, (sgm, sg)
