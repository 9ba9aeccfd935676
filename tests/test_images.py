"""The one checked image reader: damaged files are refused and commands write nothing."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from tarmac.cli import main
from tarmac.errors import TarmacError
from tarmac.images import decode_image, read_image, read_mono16

LEFT01 = "calib_chessboard_opencv_stereo/images/left01.jpg"
LEFT_CAL = "calib_chessboard_opencv_stereo/published/left_intrinsics.yml"


def test_whole_jpeg_reads(shared_data):
    img = read_image(shared_data(LEFT01))
    assert img.shape == (480, 640) and img.dtype == np.uint8


def test_truncated_jpeg_is_refused(shared_data, tmp_path):
    # The probe of issue 7: cv2.imread gives a full 640x480 image with filler rows for this.
    cut = tmp_path / "cut.jpg"
    cut.write_bytes(shared_data(LEFT01).read_bytes()[:5000])
    assert cv2.imread(str(cut), cv2.IMREAD_GRAYSCALE) is not None  # OpenCV alone accepts it
    with pytest.raises(TarmacError, match="truncated JPEG"):
        decode_image(cut)


def test_jpeg_with_damaged_scan_is_refused(shared_data, tmp_path):
    data = bytearray(shared_data(LEFT01).read_bytes())
    sos = data.rfind(b"\xff\xda")
    # Overwrite part of the entropy-coded data with marker bytes: libjpeg reports corrupt data.
    for k in range(sos + 400, sos + 460, 2):
        data[k], data[k + 1] = 0xFF, 0xD3 + (k % 3)
    bad = tmp_path / "bad.jpg"
    bad.write_bytes(bytes(data))
    with pytest.raises(TarmacError, match="corrupt JPEG"):
        decode_image(bad)


@pytest.mark.parametrize("ext", [".png", ".tiff"])
def test_truncated_png_and_tiff_are_refused(tmp_path, ext):
    img = (np.arange(64 * 48, dtype=np.uint32).reshape(48, 64) * 21).astype(np.uint16)
    whole = tmp_path / f"whole{ext}"
    assert cv2.imwrite(str(whole), img)
    assert np.array_equal(read_mono16(whole), img)
    cut = tmp_path / f"cut{ext}"
    cut.write_bytes(whole.read_bytes()[: whole.stat().st_size // 2])
    with pytest.raises(TarmacError, match="could not be read"):
        decode_image(cut)


def test_empty_missing_and_wrong_depth(tmp_path):
    empty = tmp_path / "e.png"
    empty.write_bytes(b"")
    with pytest.raises(TarmacError, match="empty"):
        decode_image(empty)
    with pytest.raises(TarmacError, match="does not exist"):
        decode_image(tmp_path / "nope.png")
    eight = tmp_path / "eight.png"
    cv2.imwrite(str(eight), np.zeros((4, 4), np.uint8))
    with pytest.raises(TarmacError, match="expected 16-bit"):
        read_mono16(eight)
    colour16 = tmp_path / "c16.png"
    cv2.imwrite(str(colour16), np.zeros((4, 4, 3), np.uint16))
    with pytest.raises(TarmacError, match="channels"):
        read_mono16(colour16)
    with pytest.raises(TarmacError, match="8-bit"):
        read_image(colour16)


def test_undistort_of_truncated_jpeg_fails_and_writes_nothing(shared_data, tmp_path, capsys):
    cut = tmp_path / "left01_cut.jpg"
    cut.write_bytes(shared_data(LEFT01).read_bytes()[:5000])
    out = tmp_path / "out.png"
    rc = main(["undistort", "--calib", str(shared_data(LEFT_CAL)), str(cut), str(out)])
    assert rc == 2
    assert "truncated JPEG" in capsys.readouterr().err
    assert not out.exists()
