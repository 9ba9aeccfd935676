"""Golden model of the Sobel core: OpenCV's Sobel in the interior, grey level, packing."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from tarmac.models import sobel as sm
from tarmac.models.window import inner_mask


def test_magnitude_is_opencv_sobel_l1_saturated(shared_data):
    img = cv2.imread(str(shared_data("homography_oxford_graf/graf/img1.png")), cv2.IMREAD_GRAYSCALE)
    gx = cv2.Sobel(img, cv2.CV_16S, 1, 0, ksize=3).astype(np.int64)
    gy = cv2.Sobel(img, cv2.CV_16S, 0, 1, ksize=3).astype(np.int64)
    ref = np.minimum(np.abs(gx) + np.abs(gy), 255)
    m = sm.magnitude(img)
    inner = inner_mask(*img.shape, 1)
    np.testing.assert_array_equal(m[inner], ref[inner])
    assert (m[~inner] == 0).all()


def test_grey_level():
    rgb = np.random.default_rng(0).integers(0, 256, (50, 60, 3), dtype=np.uint8)
    y = sm.grey(rgb)
    ref = cv2.cvtColor(rgb, cv2.COLOR_RGB2GRAY)
    assert np.abs(y.astype(int) - ref).max() <= 1
    v = np.arange(256, dtype=np.uint8)
    assert (sm.grey(np.stack([v, v, v], -1)[None]) == v).all()   # grey stays grey


def test_contour_and_packing():
    rng = np.random.default_rng(1)
    rgb = rng.integers(0, 256, (9, 10, 3), dtype=np.uint8)
    w = sm.sobel_words(rgb, 100)
    mag = sm.magnitude(sm.grey(rgb))
    assert ((w >> 24) == np.where(mag >= 100, 255, 0)).all()
    assert ((w & 0xFF) == rgb[..., 0]).all() and (((w >> 16) & 0xFF) == rgb[..., 2]).all()
    assert ((sm.sobel_words(rgb, 0) >> 24) == mag).all()
    s = sm.stream_words(rgb, 100)
    assert s[4, 5] == w[3, 4] and (s[0] == 0).all() and (s[:, 0] == 0).all()
    with pytest.raises(ValueError):
        sm.contour(mag, 256)
