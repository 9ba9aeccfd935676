"""The IR flat field (``tarmac.scene.flat`` frames, ``tarmac.sart.flatfield`` correction)."""

import numpy as np
import pytest

from tarmac.errors import TarmacError


@pytest.fixture(scope="module")
def camera():
    from tarmac.scene.generate import scene_cameras

    return scene_cameras(0.25)["ir"]


@pytest.fixture(scope="module")
def flat(camera):
    from tarmac.sart.flatfield import FlatField
    from tarmac.scene.flat import flat_frames

    return FlatField(*flat_frames(camera, 0))


def _through_lens(camera, T, seed):
    from tarmac.scene.render import IR_GAIN, IR_OFFSET, apply_ir_sensor, band_radiance, sensor_fpn

    _, _, vig = sensor_fpn(camera)
    return apply_ir_sensor(camera, IR_OFFSET + IR_GAIN * float(band_radiance(T)) * vig,
                           np.random.default_rng(seed), 1.5)


@pytest.mark.parametrize("T", [280.0, 300.0, 320.0])
def test_a_uniform_scene_comes_out_flat(camera, flat, T):
    """The vignette's dark corners (15-22 % of the signal) and the fixed pattern are gone at any
    scene temperature, also outside the two black-body temperatures: the spread left is the
    temporal noise (1.5 counts)."""
    x = _through_lens(camera, T, 7)
    y = flat.apply(x).astype(np.float64)
    h, w = x.shape
    corner, centre = (slice(0, h // 8), slice(0, w // 8)), (slice(3 * h // 8, 5 * h // 8), slice(3 * w // 8, 5 * w // 8))
    raw_dip = x[centre].mean() - x[corner].mean()
    assert raw_dip > 50  # the vignette is there in the raw counts
    assert abs(y[centre].mean() - y[corner].mean()) < 2.0
    assert y.std() < 2.5 < x.std() / 10


def test_integer_arithmetic_is_the_reference(camera, flat):
    from tarmac.sart.flatfield import flat_field_reference

    rng = np.random.default_rng(3)
    x = rng.integers(0, 16384, size=flat.offset.shape, dtype=np.uint16)
    y = flat.apply(x)
    assert y.dtype == np.uint16 and y.max() <= 16383
    assert np.array_equal(y, flat_field_reference(x, flat.offset, flat.gain, flat.level))
    assert flat.gain_range[0] < 0.95 and flat.gain_range[1] > 1.15  # the corners are boosted


def test_bad_flat_frames_are_refused():
    from tarmac.sart.flatfield import FlatField

    a = np.full((4, 4), 8000, np.uint16)
    with pytest.raises(TarmacError, match="hot frame is not above"):
        FlatField(a, a)
    with pytest.raises(TarmacError, match="two frames of one size"):
        FlatField(a, a[:2])
