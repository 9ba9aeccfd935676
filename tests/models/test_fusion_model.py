"""The fusion model against float references of the same colour-space arithmetic."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from tarmac.errors import TarmacError
from tarmac.models import fusion as fm


@pytest.fixture
def pair():
    rng = np.random.default_rng(11)
    ir = rng.integers(0, 256, (48, 64), dtype=np.uint8)
    vis = rng.integers(0, 256, (48, 64, 3), dtype=np.uint8)
    return ir, vis


@pytest.mark.parametrize("w", [0, 64, 128, 256])
def test_ycbcr_matches_float_bt601(pair, w):
    ir, vis = pair
    out = fm.fuse_frame(ir, vis, fm.FusionSettings("ycbcr", weight=w)).astype(np.float64)
    v = vis.astype(np.float64)
    y = v @ np.array([0.299, 0.587, 0.114])
    cb, cr = (v[..., 2] - y) * 0.564, (v[..., 0] - y) * 0.713
    y2 = (w * ir.astype(np.float64) + (256 - w) * y) / 256
    ref = np.stack([y2 + 1.403 * cr, y2 - 0.344 * cb - 0.714 * cr, y2 + 1.773 * cb], axis=-1)
    ref = np.clip(ref, 0, 255)
    assert np.abs(out - ref).max() <= 2.0


def test_hsv_round_trip_and_ir_hue(pair):
    ir, vis = pair
    same = fm.fuse_frame(ir, vis, fm.FusionSettings("hsv", weight=0))
    assert np.abs(same.astype(int) - vis).max() <= 3  # integer HSV -> RGB round trip
    # weight 256: the hue is the IR's (6 IR of 1536), saturation and value the visible's.
    out = fm.fuse_frame(ir, vis, fm.FusionSettings("hsv", weight=256))
    hsv = cv2.cvtColor(out, cv2.COLOR_RGB2HSV_FULL).astype(int)  # H in 0..255 for 360 deg
    ref = cv2.cvtColor(vis, cv2.COLOR_RGB2HSV_FULL).astype(int)
    sat = ref[..., 1] > 60  # hue is defined where there is colour
    dh = (hsv[..., 0] - (6 * ir.astype(int)) // 6 + 128) % 256 - 128
    assert np.abs(dh[sat]).max() <= 4
    assert np.abs(hsv[..., 2] - ref[..., 2]).max() <= 2


def test_inlay_statistics_and_threshold(pair):
    ir, vis = pair
    st = fm.ir_stats(ir)
    assert abs(st.m16 / 16 - ir.mean()) < 1 / 16
    assert abs(st.sigma16 / 16 - ir.std()) < 1 / 8
    k4 = 6
    hot = fm.hot_mask(ir, st, k4)
    ref = ir > ir.mean() + 1.5 * ir.std()
    near = np.abs(ir - (ir.mean() + 1.5 * ir.std())) < 1.0
    assert np.array_equal(hot[~near], ref[~near])
    out = fm.fuse_frame(ir, vis, fm.FusionSettings("inlay", weight=256, k4=k4), st)
    assert np.array_equal(out[~hot], vis[~hot])
    assert (out[hot][:, 1:] == 0).all() and (out[hot][:, 0] >= ir[hot]).all()


def test_inlay_uses_the_previous_frame(pair):
    ir, vis = pair
    hot_scene = ir.copy()
    hot_scene[:8, :8] = 255
    s = fm.FusionSettings("inlay", weight=256)
    first, second = fm.fuse_sequence([hot_scene, hot_scene], [vis, vis], s)
    assert np.array_equal(first, vis)  # no statistics before the first frame
    assert not np.array_equal(second, vis)


def test_max_on_grey_visible_is_the_pixel_maximum(pair):
    ir, vis = pair
    grey = np.repeat(vis[..., :1], 3, axis=2)
    out = fm.fuse_frame(ir, grey, fm.FusionSettings("max"))
    want = np.maximum(ir, grey[..., 0])
    for c in range(3):
        assert np.array_equal(out[..., c], want)


def test_bad_inputs(pair):
    ir, vis = pair
    with pytest.raises(TarmacError, match="aligned images of one size"):
        fm.fuse_frame(ir[:10], vis)
    with pytest.raises(TarmacError, match="8-bit single-channel"):
        fm.fuse_frame(ir.astype(np.uint16), vis)
    with pytest.raises(TarmacError, match="unknown fusion mode"):
        fm.FusionSettings("laplace")
    with pytest.raises(TarmacError, match="0..256"):
        fm.FusionSettings("ycbcr", weight=300)
