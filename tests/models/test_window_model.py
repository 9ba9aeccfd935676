"""Common-block models: k x k windows (borders against OpenCV), line-buffer frame form."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from tarmac.models.line_buffer import line_buffer_columns, line_buffer_model
from tarmac.models.window import windows
from tarmac.sim.check import frames_to_beats

CV_BORDER = {"replicate": cv2.BORDER_REPLICATE, "reflect101": cv2.BORDER_REFLECT_101,
             "zero": cv2.BORDER_CONSTANT}


@pytest.mark.parametrize("border", list(CV_BORDER))
@pytest.mark.parametrize("k", [3, 5])
def test_window_sum_is_opencv_box(k, border):
    img = np.random.default_rng(k).integers(0, 256, (13, 17)).astype(np.float64)
    got = windows(img, k, border).sum(axis=(2, 3))
    ref = cv2.boxFilter(img, -1, (k, k), normalize=False, borderType=CV_BORDER[border])
    np.testing.assert_array_equal(got, ref)


def test_window_taps_and_channels():
    img = np.arange(20).reshape(4, 5)
    w = windows(img, 3, "constant", value=-1)
    assert w.shape == (4, 5, 3, 3)
    assert w[1, 2].tolist() == [[1, 2, 3], [6, 7, 8], [11, 12, 13]]  # [j, i]: row j-1, col i-1
    assert w[0, 0].tolist() == [[-1, -1, -1], [-1, 0, 1], [-1, 5, 6]]
    rgb = np.stack([img, img + 100, img + 200], axis=-1)
    assert windows(rgb, 3).shape == (4, 5, 3, 3, 3)
    assert windows(rgb, 3)[1, 2, 1, 1].tolist() == [7, 107, 207]
    with pytest.raises(ValueError, match="odd"):
        windows(img, 4)
    with pytest.raises(ValueError, match="border"):
        windows(img, 3, "wrap")


@pytest.mark.parametrize("lines", [2, 3, 5])
def test_line_buffer_frame_form_equals_stream_form(lines):
    """On well-formed frames the vectorised columns equal the beat model's known slices."""
    rng = np.random.default_rng(lines)
    frames = rng.integers(0, 256, (2, 6, 7))
    cols, flags, err = line_buffer_model(frames_to_beats(frames), lines, 16)
    assert err == 0
    for n, f in enumerate(frames):
        want, valid = line_buffer_columns(f, lines)
        got = cols[n * f.size:(n + 1) * f.size].reshape(6, 7, lines)
        bits = (valid[..., None] >> np.arange(lines)) & 1
        np.testing.assert_array_equal(np.where(bits == 1, got, 0), want)
        np.testing.assert_array_equal(flags[n * f.size:(n + 1) * f.size, 2].reshape(6, 7), valid)
