"""The threshold model: OpenCV's binary threshold as reference, the stream form, bad settings."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from tarmac.models.threshold import threshold_model, threshold_stream_model
from tarmac.sim.check import frames_to_beats


@pytest.mark.parametrize("thresh", [0, 1, 127, 255])
def test_matches_opencv_binary(thresh):
    img = np.random.default_rng(thresh).integers(0, 256, (40, 50), dtype=np.uint8)
    _, ref = cv2.threshold(img, thresh - 1, 200, cv2.THRESH_BINARY) if thresh else (0, None)
    got = threshold_model(img, thresh, 0, 200)
    if thresh == 0:
        assert (got == 200).all()  # every pixel is >= 0
    else:
        np.testing.assert_array_equal(got, ref)
    assert got.dtype == np.uint8


def test_stream_form_equals_frame_form():
    rng = np.random.default_rng(1)
    frames = [rng.integers(0, 256, (3, 5)) for _ in range(2)]
    settings = [(10, 1, 2), (200, 3, 4)]
    beats = np.concatenate([frames_to_beats(f) for f in frames])
    out, err = threshold_stream_model(beats, settings)
    assert err == 0
    want = np.concatenate([threshold_model(f.astype(np.uint8), *s).ravel()
                           for f, s in zip(frames, settings)])
    np.testing.assert_array_equal(out[:, 0], want)
    np.testing.assert_array_equal(out[:, 1:], beats[:, 1:])


def test_bad_settings_and_pixels():
    img = np.zeros((2, 2), dtype=np.uint8)
    with pytest.raises(ValueError, match="thresh = 256"):
        threshold_model(img, 256)
    with pytest.raises(ValueError, match="12-bit"):
        threshold_model(np.full((2, 2), 5000, dtype=np.uint16), 10, data_w=12)
    with pytest.raises(ValueError, match="starts of frame"):
        threshold_stream_model(frames_to_beats(img), [])
