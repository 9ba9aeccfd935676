"""``tarmac stereo`` and ``tarmac stereo-eval`` (model backend; the RTL backend is in tests/rtl)."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from tarmac.cli import main
from tarmac.models.census import StereoConfig, stereo_model


def pair_files(tmp_path, colour=False, size_r=None):
    rng = np.random.default_rng(0)
    left = cv2.GaussianBlur(rng.integers(0, 256, (48, 96), dtype=np.uint8), (3, 3), 0.8)
    right = np.roll(left, -6, axis=1)
    if size_r:
        right = cv2.resize(right, size_r)
    lp, rp = tmp_path / "l.png", tmp_path / "r.png"
    if colour:
        cv2.imwrite(str(lp), np.dstack([left, left, left]))
        cv2.imwrite(str(rp), np.dstack([right, right, right]))
    else:
        cv2.imwrite(str(lp), left)
        cv2.imwrite(str(rp), right)
    return lp, rp, left, right


@pytest.mark.parametrize("colour", [False, True])
def test_writes_x16_png_and_colour_map(tmp_path, colour):
    lp, rp, left, right = pair_files(tmp_path, colour)
    out = tmp_path / "d.png"
    assert main(["stereo", str(lp), str(rp), str(out), "-D", "16", "--window", "7x7"]) == 0
    d16 = cv2.imread(str(out), cv2.IMREAD_UNCHANGED)
    assert d16.dtype == np.uint16
    assert np.array_equal(d16, stereo_model(left, right, StereoConfig(disparities=16, window=(7, 7))))
    pic = cv2.imread(str(tmp_path / "d_color.png"))
    assert pic.shape == (48, 96, 3) and not pic[:, :5].any()  # invalid left border is black


def test_sizes_differ_is_an_error_and_writes_nothing(tmp_path, capsys):
    lp, rp, _, _ = pair_files(tmp_path, size_r=(90, 48))
    out = tmp_path / "d.png"
    assert main(["stereo", str(lp), str(rp), str(out)]) == 2
    assert "one size" in capsys.readouterr().err
    assert not out.exists() and not (tmp_path / "d_color.png").exists()


@pytest.mark.parametrize("args,msg", [
    (["--window", "3x3"], "window"), (["-D", "100"], "multiple of 8"), (["--calib-left", "x.yaml"], "both"),
])
def test_bad_options(tmp_path, capsys, args, msg):
    lp, rp, _, _ = pair_files(tmp_path)
    assert main(["stereo", str(lp), str(rp), str(tmp_path / "d.png"), *args]) == 2
    assert msg in capsys.readouterr().err


def test_output_must_be_png_and_rtl_refuses_model_only_options(tmp_path, capsys):
    lp, rp, _, _ = pair_files(tmp_path)
    assert main(["stereo", str(lp), str(rp), str(tmp_path / "d.jpg")]) == 2
    assert ".png" in capsys.readouterr().err
    assert main(["stereo", str(lp), str(rp), str(tmp_path / "d.png"), "--backend", "rtl",
                 "--aggregation", "sgm"]) == 2
    assert "model only" in capsys.readouterr().err


def test_rectifies_first_with_calibration(shared_data, tmp_path):
    d = shared_data("calib_chessboard_opencv_stereo/images")
    lefts = sorted(str(p) for p in d.glob("left*.jpg"))
    rights = sorted(str(p) for p in d.glob("right*.jpg"))
    assert main(["calibrate", "--stereo", "--left", *lefts, "--right", *rights, "--board", "9x6",
                 "--square", "25", "-o", str(tmp_path / "st")]) == 0
    out = tmp_path / "d.png"
    assert main(["stereo", lefts[0], rights[0], str(out), "--calib-left", str(tmp_path / "st_left.yaml"),
                 "--calib-right", str(tmp_path / "st_right.yaml")]) == 0
    d16 = cv2.imread(str(out), cv2.IMREAD_UNCHANGED)
    assert d16.shape == (480, 640) and (d16 > 0).mean() > 0.3


def test_stereo_eval_prints_the_table(shared_data, tmp_path, capsys):
    root = shared_data("stereo_middlebury")
    md = tmp_path / "t.md"
    assert main(["stereo-eval", "--data", str(root), "-D", "64", "--markdown", str(md)]) == 0
    text = capsys.readouterr().out
    assert "cv2.StereoBM" in text and "census 5x5 sgm2 D64" in text
    assert md.read_text().startswith("| D |")
