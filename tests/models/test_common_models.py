"""Models of the common blocks: bilinear weights and sum, rounding, delay line."""

from __future__ import annotations

import numpy as np
import pytest

from tarmac.models.bilinear import bilinear, bilinear_px, bilinear_weights
from tarmac.models.common import delay_line
from tarmac.models.fixed import round_bias, round_shift, saturate_s, saturate_u


def test_weights_equal_the_products_of_eq_2_4_to_2_7():
    fx, fy = np.meshgrid(np.arange(64), np.arange(64))
    s, t, u, v = bilinear_weights(fx, fy)
    np.testing.assert_array_equal(s, (64 - fx) * (64 - fy))
    np.testing.assert_array_equal(t, (64 - fx) * fy)
    np.testing.assert_array_equal(u, fx * (64 - fy))
    np.testing.assert_array_equal(v, fx * fy)
    assert (s + t + u + v == 4096).all() and s.max() < 1 << 13


def test_bilinear_px_equals_bilinear():
    rng = np.random.default_rng(0)
    a, b, c, d = rng.integers(0, 256, (4, 5000))
    fx, fy = rng.integers(0, 64, (2, 5000))
    a[:2], b[:2], c[:2], d[:2] = 255, 255, 255, 255
    want = bilinear(a, b, c, d, fx, fy)
    got = [bilinear_px(np.int32(a[i]), np.int32(b[i]), np.int32(c[i]), np.int32(d[i]),
                       np.int32(fx[i]), np.int32(fy[i])) for i in range(a.size)]
    np.testing.assert_array_equal(got, want)
    assert want.max() <= 255 and bilinear(255, 255, 255, 255, 63, 63) == 255
    # exactly half-way rounds up: A=1, C=0, fx=32 -> 0.5 -> 1
    assert bilinear(1, 1, 0, 0, 32, 0) == 1 and bilinear(1, 0, 0, 0, 32, 32) == 0


def test_rounding_helpers():
    x = np.arange(-20, 21)
    np.testing.assert_array_equal(round_shift(x, 2), np.floor(x / 4 + 0.5).astype(np.int64))
    assert round_bias(0) == 0 and round_bias(12) == 2048 and round_shift(7, 0) == 7
    np.testing.assert_array_equal(saturate_u(np.array([0, 255, 256, 1000]), 8), [0, 255, 255, 255])
    np.testing.assert_array_equal(saturate_s(np.array([-200, -128, 127, 300]), 8), [-128, -128, 127, 127])


def test_delay_line_model():
    d = np.arange(1, 11)
    en = np.array([1, 1, 0, 1, 1, 1, 0, 0, 1, 1], dtype=bool)
    # q[t]: the word that entered `depth` enabled clocks before t
    np.testing.assert_array_equal(delay_line(d, en, 2), [0, 0, 1, 1, 2, 4, 5, 5, 5, 6])
    np.testing.assert_array_equal(delay_line(d, en, 0), d)
    with pytest.raises(ValueError):
        delay_line(d, en[:3], 1)
