"""Fusion metrics on cases whose value is known in closed form."""

from __future__ import annotations

import numpy as np
import pytest

from tarmac.errors import TarmacError
from tarmac.eval import fusion as fm


@pytest.fixture
def img():
    rng = np.random.default_rng(3)
    base = np.add.outer(np.arange(64), np.arange(80)).astype(np.float64) * 1.5
    return np.clip(base + rng.normal(0, 20, base.shape), 0, 255).round()


def test_constant_image_has_no_information():
    c = np.full((32, 40), 77.0)
    assert fm.entropy(c) == 0.0 and fm.std_dev(c) == 0.0 and fm.spatial_frequency(c) == 0.0
    assert fm.mutual_information(c, c, c) == 0.0  # H(c) = 0, so every MI is 0
    assert fm.qabf(c, c, c) == 0.0  # no edge anywhere: nothing to preserve


def test_entropy_of_uniform_levels():
    levels = np.repeat(np.arange(256), 16).reshape(64, 64)
    assert fm.entropy(levels) == pytest.approx(8.0)
    two = np.tile([0, 255], (8, 8))
    assert fm.entropy(two) == pytest.approx(1.0)


def test_spatial_frequency_of_a_ramp():
    ramp = np.tile(np.arange(50, dtype=np.float64) * 2.0, (30, 1))  # row difference 2, column 0
    assert fm.spatial_frequency(ramp) == pytest.approx(2.0)


def test_identical_inputs(img):
    # MI(a, a) = H(a), so MI = 2 H; SSIM(a, a) = 1; Qabf at full preservation is the product of
    # the two sigmoids' values at g = 1, alpha = 1.
    assert fm.mutual_information(img, img, img) == pytest.approx(2 * fm.entropy(img))
    assert fm.ssim_score(img, img, img) == pytest.approx(1.0)
    full = (0.9994 / (1 + np.exp(-15 * 0.5))) * (0.9879 / (1 + np.exp(-22 * 0.2)))
    assert fm.qabf(img, img, img) == pytest.approx(full, abs=1e-9)


def test_swapped_sources_give_the_same_score(img):
    other = np.clip(255 - img + 10, 0, 255)
    fused = 0.5 * (img + other)
    for metric in (fm.mutual_information, fm.qabf, fm.ssim_score):
        assert metric(img, other, fused) == pytest.approx(metric(other, img, fused))


def test_fused_copy_of_one_source_preserves_only_that_one(img):
    other = np.clip(np.flipud(img) * 0.7, 0, 255)
    q_self = fm.qabf(img, other, img)
    assert fm.qabf(img, img, img) > q_self > fm.qabf(img, other, np.full_like(img, 128.0))


def test_pyramid_of_identical_sources_is_the_source(img):
    assert np.abs(fm.pyramid_fusion(img, img) - img).max() < 1e-9


def test_sizes_must_match(img):
    with pytest.raises(TarmacError, match="one size"):
        fm.qabf(img, img[:10], img)
